"""spintether-fmu: space-tether models as FMI 2.0 FMUs, and the tools to study them.

>>> import spintether_fmu
>>> spintether_fmu.models()            # doctest: +ELLIPSIS
['OneBarTether', ..., 'TwoBarTether']
>>> path = spintether_fmu.fmu_path("TwoBarTether")   # built on first use
"""

from .registry import fmu_path, model_folder, models, source_root, describe

__all__ = ["fmu_path", "models", "model_folder", "source_root", "describe"]
__version__ = "0.1.0"
