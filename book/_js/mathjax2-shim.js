// ipywidgets' html-manager typesets widget labels with the MathJax 2 API (MathJax.Hub.Queue); the book
// loads MathJax 3. Give every object assigned to window.MathJax (Sphinx's config, then MathJax 3 itself)
// a tiny Hub whose Queue(["Typeset", Hub, element]) runs MathJax 3's typesetPromise on that element.
(function () {
  "use strict";
  function hub() {
    return {
      Queue: function () {
        for (var i = 0; i < arguments.length; i++) {
          var job = arguments[i];
          if (!Array.isArray(job) || job[0] !== "Typeset") continue;
          var mj = window.MathJax;
          if (mj && mj.startup && mj.startup.promise && mj.typesetPromise) {
            var el = job[2];
            mj.startup.promise.then(function () { return mj.typesetPromise(el ? [el] : undefined); });
          }
        }
      },
    };
  }
  var current = window.MathJax;
  function withHub(value) {
    if (value && typeof value === "object" && !value.Hub) {
      Object.defineProperty(value, "Hub", { value: hub(), enumerable: false, configurable: true });
    }
    return value;
  }
  Object.defineProperty(window, "MathJax", {
    configurable: true,
    get: function () { return current; },
    set: function (value) { current = withHub(value); },
  });
  withHub(current);
})();
