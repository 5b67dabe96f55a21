"""Ride-comfort evaluation of the passenger.

* :mod:`.iso2631` -- ISO 2631-1 / ISO 8041-1 frequency weightings (exact analog filters,
  sampled-signal filters, CasADi and python-control state-space forms) and metrics
  (weighted r.m.s., running r.m.s./MTVV, VDV, crest factor, multiplying factors, vibration
  total value, comfort reactions); every public name is re-exported here.
* :mod:`.index` -- the internal-displacement-deviation comfort index (imported as
  ``passenger_ocp.comfort.index``).
"""

from . import iso2631
from .iso2631 import *  # noqa: F401,F403 -- the public names of iso2631, listed in its __all__

__all__ = ["iso2631", *iso2631.__all__]
