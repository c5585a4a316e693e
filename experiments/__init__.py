"""One-off experiments: scripts that answered a question about training or the policies.

Not part of the product (not installed, not in the test paths); see README.md here.
"""
