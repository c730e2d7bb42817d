"""The learned IK pose prior of thesis chapter 5: k-means Gaussians and GP tables (prior)."""
