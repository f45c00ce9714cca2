"""playcall.verify"""
