# Limits on the files `surfgrasp transfer / lift / try` read (surfgrasp/config/inputs.py documents them).
# Clouds: transfer.max_points. Above a limit the CLI refuses the file with exit status 2.
max_mesh_faces: 300000
min_object_size_m: 0.02
max_object_size_m: 0.8
