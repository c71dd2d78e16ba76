"""Train the Walker2D HL policy from scratch (same recipe as rabbit_ppo.py, other robot).

    python recipes/walker2d_ppo.py --preset default --train.log.run-dir runs/walker2d_ppo
"""

import sys

from task_space_ppo import main, preset_cli

if __name__ == "__main__":
    main("walker2d", preset_cli("walker2d", sys.argv[1:], description=__doc__))
