"""What courtside prints and draws about a result: the paper's tables as text, matplotlib
figures as PNG, and the HTML report page."""
