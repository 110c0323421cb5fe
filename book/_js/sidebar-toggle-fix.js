/* The sidebar buttons of sphinx-book-theme 1.3.0 with pydata-sphinx-theme 0.17.1 (the pair that
 * sphinx-book-theme 1.3.0 requires: pydata-sphinx-theme==0.17.1).
 *
 * pydata-sphinx-theme 0.17 renders its own ".primary-toggle" / ".secondary-toggle" buttons in the top
 * navbar (#pst-header), before the article-header buttons that sphinx-book-theme shows; the navbar ones
 * are hidden by sphinx-book-theme's CSS. Both themes bind their click handlers with
 * document.querySelector(".primary-toggle"), i.e. to the first, hidden, button: the visible button has
 * no handler, so on a phone it opens nothing (and on a wide screen it hides nothing). Known upstream:
 * pydata/pydata-sphinx-theme#2451, executablebooks/sphinx-book-theme#988 and PR #991.
 *
 * The fix: a click on any later toggle is passed on to the first one of its kind, whose handlers do
 * the themes' own work (a wide screen: sphinx-book-theme hides or shows the sidebar; a narrow one:
 * pydata-sphinx-theme opens the sidebar as a dialog). No-op once the themes bind every button
 * themselves (there is then one button per kind, or the first has no handler to forward to: the
 * forwarded click is only dispatched, never a second open).
 */
(function () {
  "use strict";
  function forward(selector) {
    var buttons = document.querySelectorAll(selector);
    if (buttons.length < 2) return;
    var first = buttons[0];
    for (var i = 1; i < buttons.length; i++) {
      buttons[i].addEventListener("click", function (event) {
        event.preventDefault();
        event.stopImmediatePropagation();
        first.click();
      }, true);
    }
  }
  function setUp() {
    forward(".primary-toggle");
    forward(".secondary-toggle");
  }
  if (document.readyState === "loading") {
    document.addEventListener("DOMContentLoaded", setUp);
  } else {
    setUp();
  }
})();
