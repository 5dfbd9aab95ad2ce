"""cgscale: coarse-graining studies with the discrete element method.

Data flow, one module or package per stage::

    spec (YAML) -> scaling -> packing -> deck -> dispatch -> parse -> statistics -> report
"""

__version__ = "0.1.0"

#: The public Python interface (:mod:`cgscale.api`), imported on first use so that
#: ``import cgscale`` stays light for the CLI.
_API = ("expand_runs", "load_campaign", "load_results", "report", "run_campaign", "Results")


def __getattr__(name: str):  # PEP 562: lazy public API
    if name in _API:
        from cgscale import api

        return getattr(api, name)
    raise AttributeError(f"module 'cgscale' has no attribute {name!r}")


def __dir__() -> list[str]:
    return sorted([*globals(), *_API])
