"""Train the Walker2D HL policy from scratch (same recipe as rabbit_ppo.py, other robot).

    python recipes/walker2d_ppo.py default --train.log.run-dir runs/walker2d_ppo
"""

import tyro
from task_space_ppo import main, presets

if __name__ == "__main__":
    main("walker2d", tyro.extras.overridable_config_cli({k: (k, v) for k, v in presets("walker2d").items()}))
