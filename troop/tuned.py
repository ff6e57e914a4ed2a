"""`python -m troop.tuned TUNING_DIR`: a tuning's best trial as a planner config (see
`troop.app.tuned`)."""

import sys

if __name__ == "__main__":
    from troop.app.tuned import main

    sys.exit(main())
