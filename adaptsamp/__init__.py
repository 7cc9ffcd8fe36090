"""adaptsamp: adaptive information sampling with mobile robots on BoTorch GP maps."""
