"""Interfaces to the tools controller designers use, over the stepping API.

``ros`` maps observations and commands to ROS 2 messages (plain dictionaries, no ROS needed);
``gym_env`` is a Gymnasium environment over the full and the reduced model (``pip install
'bunker-exudyn[gym]'``); ``fmu`` exports either model as an FMI 2.0 co-simulation FMU
(``pip install 'bunker-exudyn[fmu]'``).
"""

#: The two models every interface offers: the planar reduced model and the full multibody model.
MODELS = ("reduced", "full")
