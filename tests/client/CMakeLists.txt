# Owned by the service work (issue 3).
