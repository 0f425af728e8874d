"""Shipped material test data (CSV), their licence and the fitted library (JSON)."""
