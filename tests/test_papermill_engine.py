"""The papermill engine of pfslam.report.driver: explorers keep their saved output, and nothing is echoed."""

from __future__ import annotations

import json
from pathlib import Path
from types import SimpleNamespace

import nbformat
import pytest

from pfslam.report.papermill_engine import ENGINE_NAME, RecordingNotebookClient, RecordingOutputWidget
from pfslam.report.driver import Chapter, execute


class _Shell:
    def __init__(self) -> None:
        self.sent: list[object] = []

    def send(self, msg: object) -> None:
        self.sent.append(msg)


def test_the_output_widget_front_end_records_without_writing_to_the_shell_socket() -> None:
    shell = _Shell()
    kernel_client = SimpleNamespace(shell_channel=shell, session=None)
    executor = SimpleNamespace(widget_state={"c1": {}})
    widget = RecordingOutputWidget("c1", {"outputs": []}, kernel_client, executor)
    msg = {"msg_type": "stream", "parent_header": {"msg_id": "m"}, "header": {"msg_type": "stream"},
           "content": {"name": "stdout", "text": "hello\n"}}
    widget.output([], msg, None, 0)
    widget.clear_output([], {"parent_header": {}, "content": {"wait": False}}, 0)
    widget.output([], msg, None, 0)
    assert shell.sent == []  # nbclient's own widget would have sent three comm messages here
    assert executor.widget_state["c1"]["outputs"][0]["text"] == "hello\n"


def test_the_engine_is_registered_and_uses_the_recording_client() -> None:
    from papermill.engines import papermill_engines

    engine = papermill_engines.get_engine(ENGINE_NAME)
    assert engine.__name__ == "RecordingEngine"
    client = RecordingNotebookClient(SimpleNamespace(nb=nbformat.v4.new_notebook()))
    assert client.widget_registry["@jupyter-widgets/output"]["OutputModel"] is RecordingOutputWidget


@pytest.mark.slow
def test_an_interact_explorer_keeps_its_output_in_the_saved_widget_state(tmp_path: Path) -> None:
    nb = nbformat.v4.new_notebook()
    nb.cells = [
        nbformat.v4.new_code_cell("n = 3", metadata={"tags": ["parameters"]}),
        nbformat.v4.new_code_cell("import ipywidgets as widgets\n"
                                  "widgets.interact(lambda k=n: print('k is', k), k=widgets.IntSlider(value=n, max=9));"),
    ]
    nb.metadata["kernelspec"] = {"name": "python3", "display_name": "Python 3", "language": "python"}
    source = tmp_path / "explorer.ipynb"
    nbformat.write(nb, source)
    out = execute(Chapter.from_notebook(source), tmp_path / "out.ipynb", tmp_path / "run", parameters={"n": 7}, timeout_s=120)
    state = json.loads(out.read_text())["metadata"]["widgets"]["application/vnd.jupyter.widget-state+json"]["state"]
    outputs = [o for w in state.values() if w["model_name"] == "OutputModel" for o in w["state"]["outputs"]]
    assert [o["text"] for o in outputs] == ["k is 7\n"]
