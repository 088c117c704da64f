"""``python -m shadelab ...``: the same command line as the ``shadelab`` script, for a
checkout run without installing (the script's exit status included)."""
from .cli import main

raise SystemExit(main())
