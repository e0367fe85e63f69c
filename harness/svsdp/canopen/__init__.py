"""CANopen device emulators of the rig's nodes, on python-canopen's LocalNode
(docs/real-rig.md): the CiA 402 servo drive (``drive``), the CiA 406 linear
encoder (``position``) and the CiA 401 analog I/O module with the pressure
transmitters and valve amplifiers (``analog_io``); ``demo`` runs them."""
