"""bunker-exudyn: flexible multibody model of the AgileX BUNKER PRO tracked robot on Exudyn.

Reference: Febbraro, Dutto, Bascetta, Ferretti, "Object-oriented modelling of a tracked vehicle
for agricultural applications", Comput. Electron. Agric. 230 (2025) 109921.
"""
__version__ = "0.1.0"
