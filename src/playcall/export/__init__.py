"""playcall.export"""
