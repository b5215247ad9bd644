"""bunker-exudyn: flexible multibody model of the AgileX BUNKER PRO tracked robot on Exudyn.

Reference: Febbraro, Dutto, Bascetta, Ferretti, "Object-oriented modelling of a tracked vehicle
for agricultural applications", Comput. Electron. Agric. 230 (2025) 109921.

Layers (each imports only from the ones before it): ``jit`` and ``params``/``io`` (the floor),
``physics``, ``model``, ``simulation``, ``studies``, ``cli``. docs/structure.md has the map.
"""
__version__ = "0.1.0"
