"""What a run writes: tables (CSV, Markdown), figures (PNG), summary.md and the exports.

Pure formatters of results computed elsewhere: DataFrames for the visibility, network
and ranging tables, the buffer, timeline, sweep and ranging plots, the ION contact plan
and the CCSDS OEM/TDM files (with readers, for round trips). Nothing here simulates.
"""
