"""`python -m shaderkit.commands ...`, the same as the `shaderkit` console script."""

import sys

from shaderkit.commands.main import main

sys.exit(main())
