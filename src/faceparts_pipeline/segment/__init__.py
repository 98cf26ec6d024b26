"""FaceParts segmentation: features, the hash-grid disentangler, labels, DBSCAN refinement, catalog."""
