"""Seed 002 (Mooij, Root & Bourgeaux: gravity-field estimation at Eros): the filter trade."""
