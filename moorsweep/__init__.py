"""moorsweep: mooring design sweeps for a 'lurking' moored AUV.

Couples lumped-mass mooring cables, a rigid 2-DOF AUV slice and a reduced-order
(wake-oscillator) hydrodynamic model, after Hu et al., J. Mar. Sci. Eng. 2025, 13, 275.
"""

__version__ = "0.1.0"
