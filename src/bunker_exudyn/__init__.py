"""bunker-exudyn: flexible multibody model of the AgileX BUNKER PRO tracked robot on Exudyn.

Reference: Febbraro, Dutto, Bascetta, Ferretti, "Object-oriented modelling of a tracked vehicle
for agricultural applications", Comput. Electron. Agric. 230 (2025) 109921.

Layers (each imports only from the ones before it): ``jit`` and ``params``/``io`` (the floor),
``physics``, ``model``, ``simulation``, ``studies``, ``cli``. docs/structure.md has the map.

At the root: :func:`load` (a result file as an xarray DataTree; the ``xarray`` extra) and
:func:`to_dataframe` (its time series as a pandas DataFrame), from
:mod:`bunker_exudyn.io.datasets`, imported when first used.
"""
__version__ = "0.1.0"
__all__ = ["__version__", "load", "to_dataframe"]


def __getattr__(name: str):
    """``load`` and ``to_dataframe`` of :mod:`bunker_exudyn.io.datasets`, imported on first use
    (``import bunker_exudyn`` stays light)."""
    if name in ("load", "to_dataframe"):
        from bunker_exudyn.io import datasets
        return getattr(datasets, name)
    raise AttributeError(f"module 'bunker_exudyn' has no attribute {name!r}")
