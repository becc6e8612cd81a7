# Ablation model.hyper.mode: ours uses `model.hyper.mode` (film in the demo); a second handle and
# rim model, trained exactly the same way but with this mode, runs as method ours-<mode> on the
# mug rows (each test object's first yaw). Stage train_ablation (dvc.yaml items: handle, rim).
hyper_mode: full
surfaces: [handle, rim]
rows: [mugs-handle, mugs-rim]
