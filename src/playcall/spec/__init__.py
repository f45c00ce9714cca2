"""playcall.spec"""
