"""playcall.console"""
