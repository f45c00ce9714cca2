"""playcall.synthesis"""
