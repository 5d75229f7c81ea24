"""Test and benchmark support, outside the product: figure generators, variants of figures,
and independent models that check the product's results."""
