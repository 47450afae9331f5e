from . import EffectSpec, ParameterSpec

EFFECT = EffectSpec(
    "damage_viscosity",
    "viscous regularisation of the layer's damage (paper Eq. 10): delays damage behind the opening, "
    "raising the peak and the fracture time at high speed and leaving a slow test (5 mm/min) unchanged",
    (ParameterSpec("viscosity_s", 0.0, 2e-3, 1e-4, "s",
                   "paper Eq. (10) gives no value, only 'less than the minimum time step'; 0 = rate-independent; "
                   "2 ms at 10 mm/s is 0.02 mm of travel, about 1% of the measured failure displacements"),),
)
