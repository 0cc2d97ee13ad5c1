"""flexexu — flexible-link manipulators and deployable structures on Exudyn.

Every quantity is SI (m, kg, s, N, rad). Angles in the API are radians.
"""

from flexexu.beam import BeamProperties, TipBody

__version__ = "0.1.0"

__all__ = ["BeamProperties", "TipBody", "__version__"]
