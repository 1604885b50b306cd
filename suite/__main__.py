# `python -m suite` puts the current folder first on the import path: a json.py, concurrent.py or
# diskcache.py there would shadow the standard library and the dependencies. It goes last
# instead (plug-ins named `module:Class` still load from it), before anything else is imported.
import os as _os
import sys as _sys

if _sys.path and _sys.path[0] in ("", _os.getcwd()):
    _sys.path.append(_os.path.abspath(_sys.path.pop(0) or "."))

from .app.cli import main  # noqa: E402

raise SystemExit(main())
