"""Neural Descriptor Fields (Simeonov et al., ICRA 2022): the paper's baseline (docs/ndf.md)."""
