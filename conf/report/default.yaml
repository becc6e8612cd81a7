experiment_note: "experiment demo (CPU-sized: fewer objects, shapes and steps than the paper)"
