"""playcall.symbolic"""
