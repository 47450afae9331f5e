"""Validation of the FE solver against the paper's measurements and simulations (``rsm validate``).

``rsm.validation.solver`` builds the table as plain data and writes it as Markdown, CSV and PNG
curves; the solver package itself (``solver/``) is physics only and imports nothing from rsm.
"""
