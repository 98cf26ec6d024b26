"""Face-part transfer evaluation: the paper's ID, AED, APD and FID with offline models."""
