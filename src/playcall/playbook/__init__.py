"""playcall.playbook"""
