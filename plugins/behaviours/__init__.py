"""gazeintent package."""
