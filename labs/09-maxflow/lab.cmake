set(lab_libs vseg_cluster)
