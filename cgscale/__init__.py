"""cgscale: coarse-graining studies with the discrete element method.

Data flow, one module or package per stage::

    spec (YAML) -> scaling -> packing -> deck -> dispatch -> parse -> statistics -> report
"""

__version__ = "0.1.0"
