"""screwdq.runtime"""
