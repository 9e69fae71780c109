"""screwdq.codegen"""
