"""``python -m tests.support.synthetic OUTDIR``, from the repository's root: write the samples."""

import sys

from .samples import main

sys.exit(main())
