from . import EffectSpec, ParameterSpec

EFFECT = EffectSpec(
    "branch_length",
    "a branch longer (hence more flexible) than the 2 x 30 mm clamp: on the tree, or in the orchard "
    "rig, the branch bends away from the pull and adds travel before the layer fails",
    (ParameterSpec("branch_half_length_mm", 30.0, 150.0, 30.0, "mm",
                   "the lab's test branches were cut 30 mm either side (Section 2.2.1); a fruiting spur on the "
                   "tree is a few to about 15 cm long (argument, not measured in the paper)"),),
)
