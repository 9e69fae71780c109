"""screwdq.verify"""
