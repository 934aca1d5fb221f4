import sys

from lga.cli import main

sys.exit(main())
