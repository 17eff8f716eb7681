set(lab_libs vseg_mesh)
