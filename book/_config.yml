# Jupyter Book 1 configuration. The book is built offline and self-contained (works from file://):
# nothing here may load a remote resource. Notebooks are executed before the build by
# `python -m pfslam.report` (papermill), never by the build itself: execute_notebooks is off and the
# toc only points at executed copies in _generated/.
title: "Particle-filter SLAM with pfslam"
author: "pfslam developers"
copyright: "2026"
logo: ""
only_build_toc_files: true
exclude_patterns: [_build, _vendor, node_modules, Thumbs.db, .DS_Store, "**.ipynb_checkpoints"]

execute:
  execute_notebooks: "off"

parse:
  myst_enable_extensions: [amsmath, colon_fence, dollarmath, substitution]
  myst_url_schemes: [mailto, http, https]

html:
  use_repository_button: false
  use_issues_button: false
  use_edit_page_button: false
  use_multitoc_numbering: true
  home_page_in_navbar: true
  baseurl: ""
  favicon: ""
  analytics:
    google_analytics_id: ""
    plausible_analytics_domain: ""
  comments:
    hypothesis: false
    utterances: false

launch_buttons:
  notebook_interface: classic
  binderhub_url: ""
  jupyterhub_url: ""
  thebe: false
  colab_url: ""
  deepnote_url: ""

repository:
  url: ""

sphinx:
  config:
    # book/_vendor/ is filled by `make vendor` (npm ci + scripts/vendor_book.py); Sphinx copies it to _static/
    html_static_path: [_vendor, _js]
    # loaded before Sphinx's MathJax config (priority < 500): maps ipywidgets' MathJax 2 calls to MathJax 3
    # sidebar-toggle-fix.js: the visible sidebar buttons of sphinx-book-theme 1.3.0 + pydata-sphinx-theme
    # 0.17.1 had no handler (the themes bind the first, hidden, navbar button): see the file
    html_js_files: [[mathjax2-shim.js, {priority: 200}], sidebar-toggle-fix.js]
    mathjax_path: mathjax/tex-mml-chtml.js
    mathjax3_config:
      tex: {tags: ams}
    # the standalone ipywidgets embed bundle, from disk instead of the default CDN (RequireJS + embed-amd)
    nb_ipywidgets_js:
      html-manager/embed.js: {}
    nb_merge_streams: true
    html_theme_options:
      use_download_button: false
      use_fullscreen_button: true
      use_repository_button: false
      use_source_button: false
      use_issues_button: false
      use_edit_page_button: false
      launch_buttons: {}
      icon_links: []
    # Jupyter Book's list without sphinx_thebe (it declares a remote thebe URL, twice)
    extensions: [sphinx_togglebutton, sphinx_copybutton, myst_nb, jupyter_book, sphinx_comments, sphinx_external_toc,
                 sphinx_design, sphinx_book_theme, sphinx_jupyterbook_latex, sphinx_multitoc_numbering]
    # the pydata theme logs an error for an unset colour mode under file://
    html_context: {default_mode: light}
    # search summaries would fetch() each page, which browsers refuse for file:// URLs
    html_show_search_summary: false
    html_show_sourcelink: false
    html_copy_source: false
    suppress_warnings: [mystnb.unknown_mime_type]
