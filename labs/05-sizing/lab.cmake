set(lab_libs vseg_volume)
