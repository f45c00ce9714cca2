"""playcall.ltl"""
