"""python -m grasplab.app.cli"""

from grasplab.app.cli import main

raise SystemExit(main())
