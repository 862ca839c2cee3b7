"""One definition per figure (specs), its Plotly builder and its files."""
