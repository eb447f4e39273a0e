import sys

from netfem.cli import main

sys.exit(main())
