"""The deck stage: templates, their parameter declarations, rendering."""
