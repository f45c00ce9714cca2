"""playcall.controller"""
