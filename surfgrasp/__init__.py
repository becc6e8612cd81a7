"""surfgrasp: one-shot grasp transfer with self-aligning implicit local surfaces."""
