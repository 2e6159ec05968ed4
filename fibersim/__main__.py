import sys

from fibersim.cli.main import main

sys.exit(main())
