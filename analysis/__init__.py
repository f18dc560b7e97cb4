"""Numbers, tables and figures from records, whoever made them."""
