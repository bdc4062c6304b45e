"""visgrasp-lite: an executable reproduction of *Deep Vision for Prosthetic Grasp*.

The package holds the data, models, grasp geometry, metrics and control code; the chapters in
``chapters/`` are narrative over its public API.
"""

__version__ = "0.1.0"

from .config import Config, get_config, profile_name  # noqa: E402
from .seeding import seed_everything  # noqa: E402

__all__ = ["Config", "get_config", "profile_name", "seed_everything", "__version__"]
