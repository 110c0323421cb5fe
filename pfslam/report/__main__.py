"""``python -m pfslam.report``: execute the chapters, build the book and the report (see :mod:`.driver`)."""

from .driver import main

raise SystemExit(main())
