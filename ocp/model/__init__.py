"""Body models: frozen data types, the OpenSim importer and the native format."""
from .types import *  # noqa: F401,F403
from .functions import *  # noqa: F401,F403
from .store import load_model  # noqa: F401,E402
