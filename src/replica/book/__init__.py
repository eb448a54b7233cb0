"""The book's machinery (GUIDE layer 4): what the chapter notebooks call to save and record.

- :mod:`.figures`: saving each figure and table under its thesis id, with its provenance;
- :mod:`.plotting`: the plots, one function per kind of thesis figure;
- :mod:`.claims`: the claims ledger (``figures/claims.csv``, ``REPRODUCTION.md``);
- :mod:`.reproduce`: running the notebooks (``python -m replica.book.reproduce``);
- :mod:`.site`: the offline HTML site of the executed book (``python -m replica.book.site``).

Import the module you use (``from replica.book import figures, claims, plotting``): plotting
loads matplotlib and the ledger pandas, so this package imports neither until asked.
"""

__all__ = ["claims", "figures", "plotting", "reproduce", "site"]
