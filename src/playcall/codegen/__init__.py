"""playcall.codegen"""
