set(lab_libs vseg_spatial)
