from . import EffectSpec, ParameterSpec

EFFECT = EffectSpec(
    "pull_azimuth",
    "the plane of the pull about the fruit axis relative to the branch: the default puts it across "
    "the branch (our reading of Figure 24); on a tree, or in a rig, it may lie along the branch",
    (ParameterSpec("azimuth_deg", 0.0, 90.0, 90.0, "deg",
                   "Figure 24 rotates the ZOY plane about X, read as the branch direction (90 deg); 0 deg = the "
                   "pull in the plane of the branch; the paper states neither for its rigs"),),
)
