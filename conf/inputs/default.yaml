# Limits on the files `surfgrasp transfer / lift / try` read (surfgrasp/config/inputs.py documents them).
# Clouds: transfer.max_points. Above a limit the CLI refuses the file with exit status 2.
max_mesh_faces: 300000
max_depth_pixels: 4194304  # 2048 x 2048; a --depth image above it is refused from its header
min_object_size_m: 0.02
max_object_size_m: 0.8
