"""Copy the browser scripts the book loads from disk out of book/node_modules into book/_vendor/.

`npm ci` (in book/, from package-lock.json) installs the pinned packages; this script copies only
what the built HTML loads, so that it works from file:// with no network:

* html-manager/  the ipywidgets embed bundle (embed.js, standalone: no RequireJS needed) and the
                 font files that webpack's bundle loads relative to the script;
* mathjax/       MathJax 3's es5 tree (tex-mml-chtml.js loads fonts and extensions relative to itself).

book/_vendor/ is git-ignored; Sphinx copies it into _build/html/_static/ (html_static_path).
Usage: python scripts/vendor_book.py [BOOK_DIR]
"""

from __future__ import annotations

import json
import shutil
import sys
from pathlib import Path


def vendor(book: Path) -> Path:
    modules = book / "node_modules"
    lock = json.loads((book / "package-lock.json").read_text())["packages"]
    out = book / "_vendor"
    if out.exists():
        shutil.rmtree(out)
    manager = modules / "@jupyter-widgets" / "html-manager" / "dist"
    mathjax = modules / "mathjax" / "es5"
    for need in (manager / "embed.js", mathjax / "tex-mml-chtml.js"):
        if not need.exists():
            raise SystemExit(f"{need} is missing: run `npm ci` in {book} first")
    (out / "html-manager").mkdir(parents=True)
    for f in sorted(manager.iterdir()):
        # the bundle itself and its hashed font files; not the AMD builds or source maps
        if f.name == "embed.js" or f.suffix in {".woff", ".woff2", ".ttf", ".eot", ".svg"}:
            shutil.copy2(f, out / "html-manager" / f.name)
    shutil.copytree(mathjax, out / "mathjax")
    versions = {name: lock[f"node_modules/{name}"]["version"] for name in ("@jupyter-widgets/html-manager", "mathjax")}
    (out / "VERSIONS.json").write_text(json.dumps(versions, indent=2) + "\n")
    return out


if __name__ == "__main__":
    book_dir = Path(sys.argv[1]) if len(sys.argv) > 1 else Path(__file__).resolve().parent.parent / "book"
    print(f"vendored into {vendor(book_dir)}")
