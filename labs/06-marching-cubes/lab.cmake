set(lab_libs vseg_surface)
