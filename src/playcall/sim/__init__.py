"""playcall.sim"""
