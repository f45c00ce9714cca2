"""playcall.runtime"""
