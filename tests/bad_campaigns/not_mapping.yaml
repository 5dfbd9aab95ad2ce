# expect-key: 
# expect-text: expected a mapping
- campaign
- smoke
